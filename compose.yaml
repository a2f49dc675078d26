# stockbridge: N service replicas sharing one PostgreSQL job store.
#
#   export POSTGRES_PASSWORD=$(openssl rand -hex 16)   # URL-safe: it goes into the --db URL
#   docker compose up -d --build                      # 3 replicas (or: podman-compose up -d)
#   STOCKBRIDGE_REPLICAS=5 docker compose up -d       # choose N at start-up
#   docker compose up -d --scale stockbridge=5        # or change N later
#
# Each replica publishes its port 8080 on a free port of STOCKBRIDGE_BIND
# (default 127.0.0.1; `docker compose port --index N stockbridge 8080` tells
# which); put a load balancer in front of them: every route answers the same
# on every replica. Set STOCKBRIDGE_TOKEN to require `Authorization: Bearer …` on every
# route but /healthz and /readyz. Jobs live in the `pgdata` volume; removing
# it (`docker compose down -v`) removes them. Checked by scripts/compose-check.
name: stockbridge

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: stockbridge
      POSTGRES_DB: stockbridge
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD (hex or alphanumeric, it goes into a URL)}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "--username=stockbridge", "--dbname=stockbridge", "--host=127.0.0.1"]
      interval: 5s
      timeout: 5s
      retries: 12
      start_period: 30s
    restart: unless-stopped

  stockbridge:
    build: .
    image: localhost/stockbridge:latest
    # The image's ENTRYPOINT is the binary; this replaces its SQLite default.
    command:
      - serve
      - --addr
      - 0.0.0.0:8080
      - --db
      - postgres://stockbridge:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/stockbridge
    environment:
      STOCKBRIDGE_TOKEN: ${STOCKBRIDGE_TOKEN:-}
    depends_on:
      postgres:
        condition: service_healthy
    deploy:
      mode: replicated  # the default, but podman-compose reads replicas only with it
      replicas: ${STOCKBRIDGE_REPLICAS:-3}
    ports:
      # Each replica's 8080 on a free host port of STOCKBRIDGE_BIND.
      - ${STOCKBRIDGE_BIND:-127.0.0.1}::8080
    # The server's own shutdown grace (--shutdown-grace-s, 10 s) plus margin:
    # running jobs finish or go back to the queue before the container is killed.
    stop_grace_period: 20s
    restart: unless-stopped

volumes:
  pgdata:
