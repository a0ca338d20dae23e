# Stable in-cluster address for cell controllers: calibd.<namespace>.svc:50051 (gRPC, h2c).
apiVersion: v1
kind: Service
metadata:
  name: calibd
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: calibd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
---
# Governing (headless) service of the StatefulSet: gives the pod calibd-0.calibd-headless.
apiVersion: v1
kind: Service
metadata:
  name: calibd-headless
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: calibd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
