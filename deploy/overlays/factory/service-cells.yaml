# Reachable from cell controllers outside the cluster: any node's address, port 30051.
# (With a load balancer on the factory network, use type: LoadBalancer instead.)
apiVersion: v1
kind: Service
metadata:
  name: calibd-cells
spec:
  type: NodePort
  externalTrafficPolicy: Local
  selector:
    app.kubernetes.io/name: calibd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      nodePort: 30051
      protocol: TCP
      appProtocol: grpc
