port: 0
bind: 127.0.0.1
workers: 2
max_scan_points: 1000000
drain_seconds: 5
log_level: info
feature:
  strategy: refined
  seed: 3
