apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: crowdrl-learner
spec:
  template:
    spec:
      containers:
        - name: learner
          args:
            - learner
            - --listen=0.0.0.0:50051
            - --run_dir=/runs/run
            - --resume
            - --config=/etc/crowdrl/run.textproto
            - --metrics_address=0.0.0.0:9400
            - --tls_cert=/etc/crowdrl-tls/learner.pem
            - --tls_key=/etc/crowdrl-tls/learner.key
            - --tls_ca=/etc/crowdrl-tls/ca.pem
            - --auth_token_file=/etc/crowdrl-tls/token
          readinessProbe:
            $patch: replace
            tcpSocket:
              port: 50051
            periodSeconds: 5
          livenessProbe:
            $patch: replace
            tcpSocket:
              port: 50051
            initialDelaySeconds: 30
            periodSeconds: 20
            failureThreshold: 6
          volumeMounts:
            - name: tls
              mountPath: /etc/crowdrl-tls
              readOnly: true
      volumes:
        - name: tls
          secret:
            secretName: crowdrl-tls
            defaultMode: 0440  # group-readable: the pods run with fsGroup 10001
