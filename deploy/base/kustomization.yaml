# calibd on Kubernetes: single node, SQLite store on a PersistentVolume.
# Render: kubectl kustomize deploy/overlays/dev   (or deploy/overlays/factory)
# Check:  scripts/check-deploy.sh
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

resources:
  - statefulset.yaml
  - service.yaml

# The selector label app.kubernetes.io/name=calibd is written in the resources themselves;
# this only adds labels to objects and pod templates, never to selectors (which are immutable).
labels:
  - pairs:
      app.kubernetes.io/part-of: calib
      app.kubernetes.io/component: calibration-service
    includeSelectors: false
    includeTemplates: true

configMapGenerator:
  - name: calibd-config
    files:
      - calibd.yaml
