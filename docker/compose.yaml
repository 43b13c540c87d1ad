# The paper's cell (devices/cell.yaml): one container per device plus the orchestrator.
#   docker compose -f docker/compose.yaml up --build
# The orchestrator waits for the operator's entry on the HMI (any OPC UA client, e.g. UaExpert
# on localhost:4844, writes HMI/State/Entry and calls HMI/Methods/Confirm); set
# OPERATOR_VALUE to answer it automatically.
x-device: &device
  build: {context: .., dockerfile: docker/Dockerfile}
  image: opcua-skills:latest
  restart: unless-stopped
  healthcheck:
    test: ["CMD", "python", "-c", "import socket; socket.create_connection(('127.0.0.1', 4840), 2)"]
    interval: 5s
    timeout: 3s
    retries: 10

services:
  safety:
    <<: *device
    command: ["opcua-skills", "serve", "/app/opcua_skills/devices/safety.yaml", "--host", "0.0.0.0", "--port", "4840"]
    ports: ["127.0.0.1:4841:4840"]
  axis:
    <<: *device
    command: ["opcua-skills", "serve", "/app/opcua_skills/devices/axis.yaml", "--host", "0.0.0.0", "--port", "4840"]
    ports: ["127.0.0.1:4842:4840"]
  robot:
    <<: *device
    command: ["opcua-skills", "serve", "/app/opcua_skills/devices/robot.yaml", "--host", "0.0.0.0", "--port", "4840"]
    ports: ["127.0.0.1:4843:4840"]
  hmi:
    <<: *device
    command: ["opcua-skills", "serve", "/app/opcua_skills/devices/hmi.yaml", "--host", "0.0.0.0", "--port", "4840"]
    ports: ["127.0.0.1:4844:4840"]
  orchestrator:
    build: {context: .., dockerfile: docker/Dockerfile}
    image: opcua-skills:latest
    command: ["sh", "-c", "exec opcua-skills cell run /app/opcua_skills/devices/cell.yaml --no-live $${OPERATOR_VALUE:+--operator-value $$OPERATOR_VALUE}"]
    environment:
      OPERATOR_VALUE: "${OPERATOR_VALUE:-}"
      OPCUA_SKILLS_ENDPOINTS: "opc.tcp://safety:4840/ opc.tcp://axis:4840/ opc.tcp://robot:4840/ opc.tcp://hmi:4840/"
    depends_on:
      safety: {condition: service_healthy}
      axis: {condition: service_healthy}
      robot: {condition: service_healthy}
      hmi: {condition: service_healthy}
