# One host with docker compose: the learner, N actors, Prometheus and Grafana.
#   docker compose -f deploy/compose/compose.yaml up --build --scale actor=4
# The run directory lives on the `runs` volume; a restarted learner resumes
# from its newest checkpoint (same --config: accepted on --resume).
# Grafana: http://localhost:3000 (dashboard "crowdrl"); Prometheus: :9090.
name: crowdrl

x-image: &image
  image: crowdrl:latest

services:
  learner:
    <<: *image
    build:
      context: ../..
      dockerfile: deploy/docker/Dockerfile
    command:
      - learner
      - --listen=0.0.0.0:50051
      - --run_dir=/runs/compose
      - --resume
      - --config=/etc/crowdrl/run.textproto
      - --metrics_address=0.0.0.0:9400
    volumes:
      - runs:/runs
      - ./run.textproto:/etc/crowdrl/run.textproto:ro
    ports:
      - "50051:50051"
      - "9400:9400"
    # SIGTERM writes a checkpoint before the learner exits.
    stop_grace_period: 60s
    restart: unless-stopped

  actor:
    <<: *image
    command:
      - actor
      - --learner=learner:50051
      - --metrics_address=0.0.0.0:9401
    depends_on:
      - learner
    # Actors reconnect by themselves; they exit 0 when training is done.
    restart: on-failure

  prometheus:
    image: prom/prometheus:v2.42.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - ../prometheus/alerts.yml:/etc/prometheus/alerts.yml:ro
    ports:
      - "9090:9090"

  grafana:
    image: grafana/grafana:10.4.2
    environment:
      GF_AUTH_ANONYMOUS_ENABLED: "true"
      GF_AUTH_ANONYMOUS_ORG_ROLE: Viewer
    volumes:
      - ./grafana-datasource.yml:/etc/grafana/provisioning/datasources/prometheus.yml:ro
      - ../grafana/provisioning/dashboards:/etc/grafana/provisioning/dashboards:ro
      - ../grafana/dashboards:/var/lib/grafana/dashboards/crowdrl:ro
    ports:
      - "3000:3000"
    depends_on:
      - prometheus

volumes:
  runs:
