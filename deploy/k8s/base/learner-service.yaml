# The learner's address for the actors (crowdrl-learner:50051) and its
# metrics port; also the StatefulSet's governing Service.
apiVersion: v1
kind: Service
metadata:
  name: crowdrl-learner
spec:
  selector:
    app.kubernetes.io/component: learner
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
    - name: metrics
      port: 9400
      targetPort: metrics
