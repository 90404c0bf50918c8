# grasp-server on Kubernetes: stateless replicas of the image `make image` builds, one Service in
# front of them, their keys and the PostgreSQL connection string in a Secret (README, "Beyond one
# machine"). PostgreSQL is an external service, or the StatefulSet in postgres.yaml.
#
#   kubectl create secret generic grasp-server \
#     --from-literal=api-key="$(openssl rand -hex 16)" \
#     --from-literal=database-url='postgresql://grasp:PASSWORD@postgres:5432/grasp'
#   kubectl apply -f deploy/kubernetes/grasp-server.yaml
#   kubectl port-forward service/grasp-server 8080:80 & curl http://127.0.0.1:8080/health
apiVersion: v1
kind: ConfigMap
metadata:
  name: grasp-server
data:
  GRASP_THREADS: "1"
  GRASP_LOG_FORMAT: json
  GRASP_DRAIN_SECONDS: "20"
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: grasp-server
  labels:
    app.kubernetes.io/name: grasp-server
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: grasp-server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: grasp-server
    spec:
      # Longer than the drain: SIGTERM, then in-flight requests are answered before the exit.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
      containers:
        - name: grasp-server
          image: localhost/grasp-server:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: http
              containerPort: 8080
          envFrom:
            - configMapRef:
                name: grasp-server
          env:
            - name: GRASP_DB
              valueFrom:
                secretKeyRef:
                  name: grasp-server
                  key: database-url
            - name: GRASP_API_KEY
              valueFrom:
                secretKeyRef:
                  name: grasp-server
                  key: api-key
          # /health is 503 while the model loads and during a drain: no traffic until ready, and
          # none to a replica that is stopping.
          readinessProbe:
            httpGet:
              path: /health
              port: http
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /health
              port: http
            initialDelaySeconds: 60
            periodSeconds: 20
            failureThreshold: 3
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              memory: 2Gi
---
apiVersion: v1
kind: Service
metadata:
  name: grasp-server
spec:
  selector:
    app.kubernetes.io/name: grasp-server
  ports:
    - name: http
      port: 80
      targetPort: http
