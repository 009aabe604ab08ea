# A small run: 2 actor pods x 8 envs, the default budget of the base.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: crowdrl-small
resources:
  - ../../base
replicas:
  - name: crowdrl-actor
    count: 2
