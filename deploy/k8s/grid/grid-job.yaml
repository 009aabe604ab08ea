# One pod per grid cell (JOB_COMPLETION_INDEX -> --cell). completions must be
# the number of cells: 4 sigma x 4 lambda x 3 seeds = 48.
apiVersion: batch/v1
kind: Job
metadata:
  name: crowdrl-grid
spec:
  completionMode: Indexed
  completions: 48
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 8
  template:
    metadata:
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9400"
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 120
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: cell
          image: crowdrl
          env:
            # The completion index (the value Kubernetes also injects as
            # JOB_COMPLETION_INDEX), read from the pod's annotation so that
            # $(CELL) below expands on every Kubernetes version with Indexed Jobs.
            - name: CELL
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          args:
            - grid
            - --config=/etc/crowdrl/configs/paper/constvel_hhattn_ours.textproto
            - --param=reward.adaptive.sigma=2,6,8,10
            - --param=reward.adaptive.decay_rate=0.005,0.05,0.1,0.2
            - --seeds=3
            - --cell=$(CELL)
            - --actors=2
            - --out=/grid/sigma_lambda
          resources:
            requests: {cpu: "3", memory: 3Gi}
            limits: {memory: 6Gi}
          volumeMounts:
            - name: grid
              mountPath: /grid
      volumes:
        - name: grid
          persistentVolumeClaim:
            claimName: crowdrl-grid
