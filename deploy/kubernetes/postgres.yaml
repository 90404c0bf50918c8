# A single PostgreSQL 15 for grasp-server, when the cluster has none to offer (a managed database
# is the better choice: point the grasp-server Secret's database-url at it instead).
#
#   kubectl create secret generic grasp-postgres --from-literal=password="$(openssl rand -hex 16)"
#   kubectl apply -f deploy/kubernetes/postgres.yaml
# grasp-server's database-url is then postgresql://grasp:PASSWORD@postgres:5432/grasp
apiVersion: v1
kind: Service
metadata:
  name: postgres
spec:
  selector:
    app.kubernetes.io/name: postgres
  ports:
    - port: 5432
  clusterIP: None
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: postgres
spec:
  serviceName: postgres
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: postgres
  template:
    metadata:
      labels:
        app.kubernetes.io/name: postgres
    spec:
      containers:
        - name: postgres
          image: docker.io/library/postgres:15-bookworm
          env:
            - name: POSTGRES_USER
              value: grasp
            - name: POSTGRES_DB
              value: grasp
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: grasp-postgres
                  key: password
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
          ports:
            - containerPort: 5432
          readinessProbe:
            exec:
              command: ["pg_isready", "-U", "grasp", "-d", "grasp"]
            periodSeconds: 5
          volumeMounts:
            - name: data
              mountPath: /var/lib/postgresql/data
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 5Gi
