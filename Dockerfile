# syntax=docker/dockerfile:1
# railcomfort image: the API and dashboard (`railcomfort serve`), and, with another command, the Dask
# scheduler and the Dask workers of docker-compose.yml. See docs/deploy.md.
FROM python:3.11-slim-bookworm

ENV PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    NUMBA_CACHE_DIR=/var/cache/railcomfort/numba \
    RAILCOMFORT_DATA_DIR=/data \
    RAILCOMFORT_FRONTEND_DIR=/app/frontend

# The runtime user owns only what it writes: its home (Dask's config), the numba cache and the result
# directory. /data is created here with that owner so that a fresh named volume mounted on it inherits it.
RUN groupadd --system --gid 10001 railcomfort \
 && useradd --system --uid 10001 --gid railcomfort --create-home --home-dir /home/railcomfort \
        --shell /usr/sbin/nologin railcomfort \
 && mkdir -p /app /data /var/cache/railcomfort/numba /opt/railcomfort \
 && chown railcomfort:railcomfort /data /var/cache/railcomfort/numba

WORKDIR /app

# Dependencies in their own layer, from pyproject.toml alone: editing the source does not reinstall
# numpy, scipy and numba. All of them ship manylinux wheels, so no compiler and no apt-get.
COPY scripts/deploy/pyproject_requirements.py /opt/railcomfort/
COPY pyproject.toml ./
RUN python /opt/railcomfort/pyproject_requirements.py pyproject.toml --extras postgres,dask --build-system \
        > /tmp/requirements.txt \
 && pip install --no-cache-dir -r /tmp/requirements.txt \
 && rm /tmp/requirements.txt

# The package itself, without touching the dependency layer. The front end stays in /app/frontend
# (RAILCOMFORT_FRONTEND_DIR): a regular install puts the package in site-packages, away from it.
COPY scripts/deploy/healthcheck.py /opt/railcomfort/
COPY README.md LICENSE ./
COPY backend/ backend/
COPY frontend/ frontend/
RUN pip install --no-cache-dir --no-deps --no-build-isolation . \
 && rm -rf build backend/*.egg-info

USER 10001:10001

# Compile the numba kernels now, as the runtime user, into NUMBA_CACHE_DIR: containers start warm.
# (numba recompiles once, into the same writable cache, on a host whose CPU differs from the build's.)
RUN python -c "import railcomfort.solver as s; s.warm_up()"

EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD ["python", "/opt/railcomfort/healthcheck.py", "http://127.0.0.1:8000/api/health"]
CMD ["railcomfort", "serve", "--host", "0.0.0.0", "--port", "8000"]
