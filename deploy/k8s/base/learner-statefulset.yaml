# One learner: gRPC on 50051, metrics on 9400, the run directory on a PVC.
# Readiness and liveness through gRPC's health service (crowdrl.v1.Learner).
# On SIGTERM it checkpoints and exits (well within the grace period); the
# restarted pod resumes from the newest checkpoint with the same arguments.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: crowdrl-learner
spec:
  serviceName: crowdrl-learner
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/component: learner
  template:
    metadata:
      labels:
        app.kubernetes.io/component: learner
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9400"
    spec:
      terminationGracePeriodSeconds: 120
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: learner
          image: crowdrl
          args:
            - learner
            - --listen=0.0.0.0:50051
            - --run_dir=/runs/run
            - --resume
            - --config=/etc/crowdrl/run.textproto
            - --metrics_address=0.0.0.0:9400
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9400
          readinessProbe:
            grpc:
              port: 50051
              service: crowdrl.v1.Learner
            periodSeconds: 5
          livenessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 30
            periodSeconds: 20
            failureThreshold: 6
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {memory: 4Gi}
          volumeMounts:
            - name: runs
              mountPath: /runs
            - name: run-config
              mountPath: /etc/crowdrl
              readOnly: true
      volumes:
        - name: run-config
          configMap:
            name: crowdrl-run-config
  volumeClaimTemplates:
    - metadata:
        name: runs
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests:
            storage: 10Gi
