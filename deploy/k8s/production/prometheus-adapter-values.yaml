# Values for the prometheus-community/prometheus-adapter Helm chart (not a kustomize resource): it serves the
# custom metric bridgeinspect_operations_in_flight per pod, which autoscalers.yaml targets. The gauge is the
# shared runtime's (services/core/src/bridgeinspect/core/metrics.py: operations accepted and not yet
# finished, label service); Prometheus scrapes the pods by their prometheus.io/* annotations with the usual
# kubernetes-pods job, which adds the namespace and pod labels this rule maps to resources.
#   helm install prometheus-adapter prometheus-community/prometheus-adapter -n monitoring \
#     -f deploy/k8s/production/prometheus-adapter-values.yaml
rules:
  default: false
  custom:
  - seriesQuery: 'bridgeinspect_operations_in_flight{namespace!="",pod!=""}'
    resources:
      overrides:
        namespace:
          resource: namespace
        pod:
          resource: pod
    name:
      matches: ^bridgeinspect_operations_in_flight$
      as: bridgeinspect_operations_in_flight
    metricsQuery: sum(<<.Series>>{<<.LabelMatchers>>}) by (<<.GroupBy>>)
