# Only cell controllers may talk to calibd: pods labelled calib.io/role=cell-controller in any
# namespace, and hosts of the cell network (placeholder CIDR: set yours).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: calibd-ingress
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: calibd
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - namespaceSelector: {}
          podSelector:
            matchLabels:
              calib.io/role: cell-controller
        - ipBlock:
            cidr: 192.0.2.0/24
      ports:
        - protocol: TCP
          port: 50051
