# One replica of everything, a single-node MinIO and one Zenoh router (python -m bridgeinspect.core.router):
# a laptop cluster (kind, minikube, k3d) with the images built by deploy/containers/build.sh and loaded into it.
#   kustomize build deploy/k8s/dev | kubectl apply -f -
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: bridgeinspect-dev
resources:
- namespace.yaml
- ../base
- minio.yaml
- zenoh-router.yaml
configMapGenerator:
- name: bridgeinspect-config
  behavior: merge
  envs:
  - config.env
# Development credentials only; production takes its Secrets from the cluster (deploy/README.md).
secretGenerator:
- name: bridgeinspect-s3
  literals:
  - access-key=bridgeinspect-dev
  - secret-key=bridgeinspect-dev-secret
- name: bridgeinspect-gateway
  literals:
  - admin-key=dev-admin-key
  - api-key-secret=dev-api-key-secret
