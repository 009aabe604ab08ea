# Grafana dashboard provider: loads deploy/grafana/dashboards/*.json.
# Mount deploy/grafana/dashboards at /var/lib/grafana/dashboards/crowdrl.
apiVersion: 1
providers:
  - name: crowdrl
    folder: crowdrl
    type: file
    options:
      path: /var/lib/grafana/dashboards/crowdrl
