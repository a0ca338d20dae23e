# Production on a factory cluster next to the robot cells. Set the image to your registry
# (the name below is a placeholder), the storage class to a local/replicated class of the
# node pool, and the cell network CIDR in networkpolicy.yaml.
# kubectl apply -k deploy/overlays/factory
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

namespace: calib

resources:
  - ../../base
  - namespace.yaml
  - service-cells.yaml
  - networkpolicy.yaml

images:
  - name: localhost/calibd
    newName: registry.factory.invalid/calib/calibd
    newTag: "0.1.0"

configMapGenerator:
  - name: calibd-config
    behavior: replace
    files:
      - calibd.yaml

patches:
  - path: statefulset-patch.yaml
