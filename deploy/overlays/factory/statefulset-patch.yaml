apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: calibd
spec:
  template:
    spec:
      # A calibration job may take tens of seconds: drain 60 s, then 30 s margin.
      terminationGracePeriodSeconds: 90
      containers:
        - name: calibd
          imagePullPolicy: IfNotPresent
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "4"
              memory: 6Gi
          # calibd serves TLS here and kubelet's native gRPC probes cannot: the probes run
          # calibctl in the container against the loopback address, checking the server's
          # certificate with the Secret's CA for the in-cluster name (health needs no token).
          startupProbe:
            grpc: null
            exec:
              command: ["/usr/local/bin/calibctl", "--server", "127.0.0.1:50051", "--timeout", "2",
                        "--tls-ca", "/etc/calib-secrets/tls/ca.crt",
                        "--tls-server-name", "calibd.calib.svc", "health"]
            periodSeconds: 2
            timeoutSeconds: 3
            failureThreshold: 30
          livenessProbe:
            grpc: null
            exec:
              command: ["/usr/local/bin/calibctl", "--server", "127.0.0.1:50051", "--timeout", "2",
                        "--tls-ca", "/etc/calib-secrets/tls/ca.crt",
                        "--tls-server-name", "calibd.calib.svc", "health"]
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            grpc: null
            exec:
              command: ["/usr/local/bin/calibctl", "--server", "127.0.0.1:50051", "--timeout", "2",
                        "--tls-ca", "/etc/calib-secrets/tls/ca.crt",
                        "--tls-server-name", "calibd.calib.svc",
                        "health", "--service", "calib.v1.CalibrationService"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          volumeMounts:
            - name: tls
              mountPath: /etc/calib-secrets/tls
              readOnly: true
            - name: tokens
              mountPath: /etc/calib-secrets/tokens
              readOnly: true
      volumes:
        # kubernetes.io/tls Secret: tls.crt (for calibd.calib.svc and the factory host name),
        # tls.key, ca.crt (the CA the probes and the cells trust).
        - name: tls
          secret:
            secretName: calibd-tls
            defaultMode: 0440
        # tokens.yaml: name, role, sha256 per token (never the tokens themselves).
        - name: tokens
          secret:
            secretName: calibd-tokens
            defaultMode: 0440
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 50Gi
