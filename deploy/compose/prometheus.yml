# Prometheus for deploy/compose: the learner by name, every actor replica
# through Docker's DNS (the service name resolves to all of them).
global:
  scrape_interval: 5s
  evaluation_interval: 15s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: crowdrl-learner
    static_configs:
      - targets: ["learner:9400"]
  - job_name: crowdrl-actor
    dns_sd_configs:
      - names: ["actor"]
        type: A
        port: 9401
