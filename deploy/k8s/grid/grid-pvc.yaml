# The grid directory, shared by every cell's pod.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: crowdrl-grid
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 50Gi
