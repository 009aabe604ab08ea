# Alert rules for a crowdrl training run. Checked by the tests with
# `promtool check rules`; every metric named here is checked against a live
# /metrics page.
groups:
  - name: crowdrl
    rules:
      - alert: CrowdrlNoUpdate
        expr: increase(crowdrl_learner_updates_total[5m]) == 0
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "No PPO update for 5 minutes"
          description: "The learner {{ $labels.instance }} has not finished an update in 5 minutes: actors gone, learner stuck or stopped."
      - alert: CrowdrlSuccessRateCollapse
        expr: >
          max_over_time(crowdrl_learner_success_rate[1h]) > 0.2
          and crowdrl_learner_success_rate < 0.5 * max_over_time(crowdrl_learner_success_rate[1h])
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "Training success rate fell below half of its 1 h maximum"
          description: "Success rate {{ $value }} on {{ $labels.instance }}; check the learning rate and reward settings."
      - alert: CrowdrlActorsGone
        expr: crowdrl_learner_connected_actors == 0
        for: 2m
        labels:
          severity: critical
        annotations:
          summary: "No actor connected to the learner for 2 minutes"
          description: "The learner {{ $labels.instance }} has no open trajectory stream."
      - alert: CrowdrlPolicyLagHigh
        expr: >
          histogram_quantile(0.9, sum by (le, instance) (rate(crowdrl_learner_policy_lag_bucket[5m]))) > 2
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "90% of the training chunks are more than 2 versions old"
          description: "Policy lag p90 {{ $value }} on {{ $labels.instance }}: the learner is slower than the actors (async mode)."
      - alert: CrowdrlMalformedChunks
        expr: rate(crowdrl_learner_chunks_dropped_total{reason=~"invalid_tensor|slot_mismatch|future_version|unknown_lease|too_large"}[5m]) > 0
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "The learner keeps refusing malformed chunks"
          description: "Reason {{ $labels.reason }} on {{ $labels.instance }}: a misconfigured or foreign actor."
      - alert: CrowdrlUnauthenticatedCalls
        expr: rate(crowdrl_learner_unauthenticated_total[5m]) > 0
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "Clients without valid credentials keep calling the learner"
          description: "Reason {{ $labels.reason }} on {{ $labels.instance }}: an actor with a stale token or certificate, or a stranger."
