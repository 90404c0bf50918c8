# grasp-server beyond one machine: PostgreSQL as the one store, replicas of the image that
# `make image` builds (docker/Dockerfile), and nginx balancing them (README, "Beyond one machine").
#
#   make image                                   # grasp-server:0.1.0, with podman (or docker)
#   export GRASP_API_KEY=$(openssl rand -hex 16) POSTGRES_PASSWORD=$(openssl rand -hex 16)
#   docker compose -f docker/compose.yaml up -d --scale grasp=3
#   curl http://127.0.0.1:8080/health            # through nginx, to any replica
#   docker compose -f docker/compose.yaml down   # the database stays in the volume grasp-postgres
#
# Every replica reads and writes the same database: an edit through one changes the answers of
# all of them within a second (LISTEN/NOTIFY), a head trained through one is served by all.
name: grasp

services:
  postgres:
    image: docker.io/library/postgres:15-bookworm
    environment:
      POSTGRES_USER: grasp
      POSTGRES_DB: grasp
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - grasp-postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "grasp", "-d", "grasp"]
      interval: 5s
      timeout: 5s
      retries: 10

  grasp:
    image: localhost/grasp-server:0.1.0
    depends_on:
      postgres:
        condition: service_healthy
    environment:
      GRASP_DB: postgresql://grasp:${POSTGRES_PASSWORD}@postgres:5432/grasp
      GRASP_API_KEY: ${GRASP_API_KEY:?set GRASP_API_KEY}
      GRASP_THREADS: "1"
    # No published port: clients reach the replicas through nginx. The image's HEALTHCHECK
    # (grasp-server health) tells compose when a replica is ready.
    expose:
      - "8080"
    restart: unless-stopped

  nginx:
    image: docker.io/library/nginx:1.22
    depends_on:
      - grasp
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - ../deploy/nginx/replicas.conf:/etc/nginx/conf.d/default.conf:ro
    restart: unless-stopped

volumes:
  grasp-postgres:
