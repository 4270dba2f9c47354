# Nothing reaches a bridgeinspect pod unless a policy beside its manifest lets it in: each service's gRPC port
# only from its callers (the gateway; the planner for quality-sim), metrics only from the monitoring namespace.
# The kubelet's probes come from the node and are not subject to these policies.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: default-deny-ingress
spec:
  podSelector: {}
  policyTypes:
  - Ingress
