# One image for every service of an opcua-skills cell: the device servers, the orchestrator and the
# provisioning of secure mode. docker/compose.yaml (from `opcua-skills cell compose`) builds it once.
FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1

# The dependencies, pinned, in a layer of their own: it is rebuilt only when requirements.lock changes.
COPY requirements.lock /tmp/requirements.lock
RUN pip install -r /tmp/requirements.lock && rm /tmp/requirements.lock

# A user of its own and the folders it writes: /data (the working folder: outputs such as
# cell-output/), /state (the state root: journals, certificates; a volume per service in compose) and
# /shared (secure mode's users, trust list and certificates, made by the provisioning service).
RUN useradd --create-home --uid 10001 --user-group skills \
    && install -d -o skills -g skills -m 0700 /data /state /shared
ENV OPCUA_SKILLS_STATE_DIR=/state

# The package last, without its dependencies: a code change rebuilds only this layer.
COPY pyproject.toml README.md /tmp/src/
COPY opcua_skills /tmp/src/opcua_skills
RUN pip install --no-deps /tmp/src && rm -rf /tmp/src

USER skills
WORKDIR /data
EXPOSE 4840
# A device: opcua-skills serve /cell/<device>.yaml --host 0.0.0.0 --port 4840 --state-dir /state
CMD ["opcua-skills", "--help"]
