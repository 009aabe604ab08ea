# Grafana data source: the Prometheus that scrapes crowdrl
# (deploy/prometheus/prometheus.yml). Change the URL to yours.
apiVersion: 1
datasources:
  - name: Prometheus
    type: prometheus
    access: proxy
    url: http://localhost:9090
    isDefault: true
