# calibd configuration (mounted at /etc/calib/calibd.yaml, named by CALIBD_CONFIG).
# Precedence: flag > env > this file > built-in default. The image sets CALIBD_DATA_DIR=/data.
port: 50051
bind: 0.0.0.0
workers: 2
max_scan_points: 2000000
# Must stay below the pod's terminationGracePeriodSeconds (statefulset.yaml).
drain_seconds: 20
log_level: info
