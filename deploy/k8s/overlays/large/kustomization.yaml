# A large run: 16 actor pods x 16 envs feeding 64-env batches, the paper's
# 20 M env steps with the full HH Attn network; the learner gets 8 cores.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: crowdrl-large
resources:
  - ../../base
replicas:
  - name: crowdrl-actor
    count: 16
configMapGenerator:
  - name: crowdrl-run-config
    behavior: replace
    files:
      - run.textproto
patches:
  - target:
      kind: StatefulSet
      name: crowdrl-learner
    patch: |-
      - op: replace
        path: /spec/template/spec/containers/0/resources
        value: {requests: {cpu: "8", memory: 8Gi}, limits: {memory: 16Gi}}
      - op: add
        path: /spec/template/spec/containers/0/args/-
        value: --torch_threads=8
