# crowdrl on Kubernetes: the learner StatefulSet (run directory on a PVC),
# its Service (gRPC 50051, metrics 9400), the actors Deployment (replicas =
# the scaling knob; envs per actor = distributed.envs_per_actor of the run
# config) and the run config as a ConfigMap. Render: kubectl kustomize
# deploy/k8s/overlays/small (or large); apply: kubectl apply -k <overlay>.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/name: crowdrl
    includeSelectors: true
resources:
  - learner-statefulset.yaml
  - learner-service.yaml
  - actors-deployment.yaml
configMapGenerator:
  - name: crowdrl-run-config
    files:
      - run.textproto
images:
  - name: crowdrl
    newName: crowdrl
    newTag: latest
