# One image for the web app and the workers (docker-compose.yml picks the command).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    LEGPRESS_DATA_DIR=/data

WORKDIR /app
COPY pyproject.toml README.md alembic.ini ./
COPY engine ./engine
COPY app ./app
COPY migrations ./migrations
COPY templates ./templates
COPY static ./static
# Editable: the app finds migrations/, templates/ and static/ next to its package.
RUN pip install -e . && useradd --create-home --uid 1000 legpress && mkdir -p /data \
    && chown legpress /data

USER legpress
EXPOSE 8000
HEALTHCHECK --interval=15s --timeout=5s --retries=5 \
    CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"
CMD ["legpress", "serve", "--host", "0.0.0.0", "--port", "8000", "--no-worker"]
