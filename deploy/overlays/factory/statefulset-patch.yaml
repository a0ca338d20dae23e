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
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 50Gi
