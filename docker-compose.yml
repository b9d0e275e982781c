# Production-like stack: PostgreSQL, Redis, the web app and N fit workers from one image.
#   LEGPRESS_SECRET_KEY=$(python -c "import secrets; print(secrets.token_urlsafe(48))") \
#   POSTGRES_PASSWORD=... docker compose up --build --scale worker=4
# Then: docker compose exec web legpress create-coach --team "My team" --email me@example.org
# Behind a real certificate (the recording page needs HTTPS on a phone): a public DNS name that
# points here, ports 80 and 443 open, and the "https" profile (Caddy gets and renews the
# certificate from Let's Encrypt, and forwards to web):
#   LEGPRESS_DOMAIN=legpress.example.org LEGPRESS_BIND=127.0.0.1 \
#   LEGPRESS_FORWARDED_ALLOW_IPS=172.16.0.0/12 docker compose --profile https up -d

x-legpress-env: &legpress-env
  LEGPRESS_ENV: production
  LEGPRESS_SECRET_KEY: ${LEGPRESS_SECRET_KEY:?set LEGPRESS_SECRET_KEY to a random string of 32+ characters}
  LEGPRESS_DATABASE_URL: postgresql+psycopg://legpress:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@db:5432/legpress
  LEGPRESS_REDIS_URL: redis://redis:6379/0
  LEGPRESS_COOKIE_SECURE: ${LEGPRESS_COOKIE_SECURE:-true}
  LEGPRESS_WORKER_PROCESSES: ${LEGPRESS_WORKER_PROCESSES:-2}
  # the proxy's network, whose X-Forwarded-For and -Proto are believed (default: none)
  LEGPRESS_FORWARDED_ALLOW_IPS: ${LEGPRESS_FORWARDED_ALLOW_IPS:-}

services:
  db:
    image: postgres:16
    environment:
      POSTGRES_DB: legpress
      POSTGRES_USER: legpress
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U legpress -d legpress"]
      interval: 5s
      timeout: 5s
      retries: 20
    restart: unless-stopped

  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20
    restart: unless-stopped

  migrate:
    build: .
    image: legpress:latest
    command: ["legpress", "migrate"]
    environment: *legpress-env
    depends_on:
      db:
        condition: service_healthy
    restart: "no"

  web:
    build: .
    image: legpress:latest
    command: ["legpress", "serve", "--host", "0.0.0.0", "--port", "8000", "--no-worker"]
    environment: *legpress-env
    ports:
      # LEGPRESS_BIND=127.0.0.1 behind the proxy: nobody reaches the app around it
      - "${LEGPRESS_BIND:-0.0.0.0}:${LEGPRESS_PORT:-8000}:8000"
    depends_on:
      migrate:
        condition: service_completed_successfully
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]
      interval: 15s
      timeout: 5s
      retries: 5
    restart: unless-stopped

  worker:
    image: legpress:latest
    command: ["legpress", "worker"]
    environment: *legpress-env
    depends_on:
      migrate:
        condition: service_completed_successfully
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import redis, os; redis.Redis.from_url(os.environ['LEGPRESS_REDIS_URL']).ping()"]
      interval: 30s
      timeout: 5s
      retries: 5
    stop_grace_period: 60s
    restart: unless-stopped

  proxy:
    image: caddy:2
    profiles: ["https"]
    command:
      - caddy
      - reverse-proxy
      - --from
      - ${LEGPRESS_DOMAIN:-localhost}  # the public DNS name (compose reads every service's variables)
      - --to
      - web:8000
    ports:
      - "80:80"
      - "443:443"
    volumes:
      - caddydata:/data
    depends_on:
      web:
        condition: service_healthy
    restart: unless-stopped

volumes:
  pgdata:
  redisdata:
  caddydata:
