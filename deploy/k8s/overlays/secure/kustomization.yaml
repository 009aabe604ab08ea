# The small run with mutual TLS and a shared token (docs/reliability.md,
# "Who may connect"). Needs a Secret crowdrl-tls in the namespace holding
# ca.pem, learner.pem, learner.key, actor.pem, actor.key and token:
#   scripts/make_certs.sh certs crowdrl-learner crowdrl-learner.crowdrl-secure.svc
#   kubectl -n crowdrl-secure create secret generic crowdrl-tls --from-file=certs/
# The learner's certificate must name the Service the actors dial.
# Kubernetes' gRPC probes speak plaintext, so the learner's probes are TCP.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: crowdrl-secure
resources:
  - ../../base
replicas:
  - name: crowdrl-actor
    count: 2
patches:
  - path: learner-tls.yaml
  - path: actors-tls.yaml
