# The cell PaperModule, generated from ../devices/cell.yaml by `opcua-skills cell compose`: regenerate it after changing the cell's devices or ports.
#   docker-compose -f FILE build
#   OPERATOR_VALUE=... docker-compose -f FILE up --exit-code-from orchestrator
#   docker-compose -f FILE down        # -v also deletes the state volumes (journals, certificates)
# Host ports: <DEVICE>_PORT (default: the cell file's), bound to $OPCUA_SKILLS_PUBLISH (default 127.0.0.1).
services:
  safety:
    image: opcua-skills:latest
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: [opcua-skills, serve, /cell/safety.yaml, --host, 0.0.0.0, --port, '4841', --state-dir, /state]
    ports: ['${OPCUA_SKILLS_PUBLISH:-127.0.0.1}:${SAFETY_PORT:-4841}:4841']
    volumes: ['../devices:/cell:ro', 'safety-state:/state']
    restart: unless-stopped
    healthcheck:
      test: [CMD-SHELL, 'python -m opcua_skills.containers.health opc.tcp://127.0.0.1:4841/']
      interval: 5s
      timeout: 20s
      retries: 5
      start_period: 60s
  axis:
    image: opcua-skills:latest
    command: [opcua-skills, serve, /cell/axis.yaml, --host, 0.0.0.0, --port, '4842', --state-dir, /state]
    ports: ['${OPCUA_SKILLS_PUBLISH:-127.0.0.1}:${AXIS_PORT:-4842}:4842']
    volumes: ['../devices:/cell:ro', 'axis-state:/state']
    restart: unless-stopped
    healthcheck:
      test: [CMD-SHELL, 'python -m opcua_skills.containers.health opc.tcp://127.0.0.1:4842/']
      interval: 5s
      timeout: 20s
      retries: 5
      start_period: 60s
  robot:
    image: opcua-skills:latest
    command: [opcua-skills, serve, /cell/robot.yaml, --host, 0.0.0.0, --port, '4843', --state-dir, /state]
    ports: ['${OPCUA_SKILLS_PUBLISH:-127.0.0.1}:${ROBOT_PORT:-4843}:4843']
    volumes: ['../devices:/cell:ro', 'robot-state:/state']
    restart: unless-stopped
    healthcheck:
      test: [CMD-SHELL, 'python -m opcua_skills.containers.health opc.tcp://127.0.0.1:4843/']
      interval: 5s
      timeout: 20s
      retries: 5
      start_period: 60s
  hmi:
    image: opcua-skills:latest
    command: [opcua-skills, serve, /cell/hmi.yaml, --host, 0.0.0.0, --port, '4844', --state-dir, /state]
    ports: ['${OPCUA_SKILLS_PUBLISH:-127.0.0.1}:${HMI_PORT:-4844}:4844']
    volumes: ['../devices:/cell:ro', 'hmi-state:/state']
    restart: unless-stopped
    healthcheck:
      test: [CMD-SHELL, 'python -m opcua_skills.containers.health opc.tcp://127.0.0.1:4844/']
      interval: 5s
      timeout: 20s
      retries: 5
      start_period: 60s
  orchestrator:
    image: opcua-skills:latest
    command: [sh, -c, 'exec opcua-skills cell run /cell/cell.yaml --no-live --endpoint opc.tcp://safety:4841/ --endpoint opc.tcp://axis:4842/ --endpoint opc.tcp://robot:4843/ --endpoint opc.tcp://hmi:4844/ $${OPERATOR_VALUE:+--operator-value "$$OPERATOR_VALUE"} $${TASK_TIMEOUT:+--timeout "$$TASK_TIMEOUT"}']
    environment:
      OPERATOR_VALUE: ${OPERATOR_VALUE:-}
      TASK_TIMEOUT: ${TASK_TIMEOUT:-}
    volumes: ['../devices:/cell:ro', 'orchestrator-state:/state', 'orchestrator-output:/data']
    depends_on:
      safety:
        condition: service_healthy
      axis:
        condition: service_healthy
      robot:
        condition: service_healthy
      hmi:
        condition: service_healthy
volumes:
  safety-state: {}
  axis-state: {}
  robot-state: {}
  hmi-state: {}
  orchestrator-state: {}
  orchestrator-output: {}
