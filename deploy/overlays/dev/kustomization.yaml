# Development cluster (kind/minikube/k3s on a workstation): the locally built image, small
# volume and requests, debug logging. kubectl apply -k deploy/overlays/dev
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

namespace: calib-dev

resources:
  - ../../base
  - namespace.yaml

images:
  - name: localhost/calibd
    newTag: latest

configMapGenerator:
  - name: calibd-config
    behavior: replace
    files:
      - calibd.yaml

patches:
  - path: statefulset-patch.yaml
