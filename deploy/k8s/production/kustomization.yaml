# Many bridges at once: every service and the gateway scaled by its own HorizontalPodAutoscaler (CPU and queued
# operations from Prometheus through prometheus-adapter), mutual TLS between the gateway and the services from
# mounted secrets, a 4-node distributed MinIO and two linked Zenoh routers. deploy/README.md lists the Secrets
# to create first and the images to set (`kustomize edit set image`).
#   kustomize build deploy/k8s/production | kubectl apply -f -
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: bridgeinspect
resources:
- namespace.yaml
- ../base
- minio.yaml
- zenoh-routers.yaml
- autoscalers.yaml
patches:
- path: deployments.yaml
configMapGenerator:
- name: bridgeinspect-config
  behavior: merge
  envs:
  - config.env
images:
# The official zenohd at the version of the services' eclipse-zenoh (uv.lock). Pin its digest at release:
#   deploy/containers/build.sh pin   (writes digest: here from the registry you pull through)
- name: eclipse/zenoh
  newTag: 1.10.2
