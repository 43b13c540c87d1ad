# One image for every device server and the orchestrator of an opcua-skills cell.
FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1
WORKDIR /app
COPY pyproject.toml README.md ./
COPY opcua_skills ./opcua_skills
RUN pip install . && useradd --create-home --uid 10001 skills
USER skills
EXPOSE 4840
# A device: opcua-skills serve /app/opcua_skills/devices/<device>.yaml --host 0.0.0.0 --port 4840
CMD ["opcua-skills", "--help"]
