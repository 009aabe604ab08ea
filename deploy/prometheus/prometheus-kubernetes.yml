# Prometheus scrape config for crowdrl on Kubernetes: every pod annotated
#   prometheus.io/scrape: "true", prometheus.io/port: "<metrics port>"
# is scraped (the learner StatefulSet and the actor Deployment carry them);
# the pod's app.kubernetes.io/component label (learner or actor) becomes the
# `component` label. Debian's promtool is built without Kubernetes service discovery,
# so the tests check this file with kubernetes_sd_configs swapped for
# static_configs (everything else, relabelling included, as written).
global:
  scrape_interval: 15s
  evaluation_interval: 15s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: crowdrl
    kubernetes_sd_configs:
      - role: pod
    relabel_configs:
      - source_labels: [__meta_kubernetes_pod_annotation_prometheus_io_scrape]
        action: keep
        regex: "true"
      - source_labels: [__address__, __meta_kubernetes_pod_annotation_prometheus_io_port]
        action: replace
        regex: ([^:]+)(?::\d+)?;(\d+)
        replacement: $1:$2
        target_label: __address__
      - source_labels: [__meta_kubernetes_pod_label_app_kubernetes_io_component]
        target_label: component
      - source_labels: [__meta_kubernetes_namespace]
        target_label: namespace
      - source_labels: [__meta_kubernetes_pod_name]
        target_label: pod
