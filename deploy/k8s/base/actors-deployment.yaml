# The actors: each pod steps distributed.envs_per_actor envs (from the run
# config the learner sends) and streams chunks to crowdrl-learner:50051;
# replicas is the scaling knob. They reconnect by themselves and exit 0 when
# the run is finished.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: crowdrl-actor
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/component: actor
  template:
    metadata:
      labels:
        app.kubernetes.io/component: actor
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9401"
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: actor
          image: crowdrl
          args:
            - actor
            - --learner=crowdrl-learner:50051
            - --metrics_address=0.0.0.0:9401
          ports:
            - name: metrics
              containerPort: 9401
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {memory: 1Gi}
