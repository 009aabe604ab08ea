apiVersion: apps/v1
kind: Deployment
metadata:
  name: crowdrl-actor
spec:
  template:
    spec:
      securityContext:
        fsGroup: 10001
      containers:
        - name: actor
          args:
            - actor
            - --learner=crowdrl-learner:50051
            - --metrics_address=0.0.0.0:9401
            - --tls_ca=/etc/crowdrl-tls/ca.pem
            - --tls_cert=/etc/crowdrl-tls/actor.pem
            - --tls_key=/etc/crowdrl-tls/actor.key
            - --auth_token_file=/etc/crowdrl-tls/token
          volumeMounts:
            - name: tls
              mountPath: /etc/crowdrl-tls
              readOnly: true
      volumes:
        - name: tls
          secret:
            secretName: crowdrl-tls
            defaultMode: 0440  # group-readable: the pods run with fsGroup 10001
