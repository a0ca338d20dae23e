apiVersion: v1
kind: Namespace
metadata:
  name: calib
  labels:
    pod-security.kubernetes.io/enforce: restricted
