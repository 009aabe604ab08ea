# Prometheus scrape config for a run on one machine:
#   crowdrl train --metrics_address=127.0.0.1:9400 --actors=2
# serves the learner on :9400 and the actors on :9401, :9402, ...
# Start: prometheus --config.file=deploy/prometheus/prometheus.yml
# Checked by the tests with `promtool check config`.
global:
  scrape_interval: 5s
  evaluation_interval: 15s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: crowdrl-learner
    static_configs:
      - targets: ["127.0.0.1:9400"]
  - job_name: crowdrl-actor
    static_configs:
      - targets: ["127.0.0.1:9401", "127.0.0.1:9402", "127.0.0.1:9403", "127.0.0.1:9404"]
