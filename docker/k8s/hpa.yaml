# Replicas follow CPU: each request is a model call on the pod's 2 compute threads, so CPU is
# the load. Scaling down ends pods, and with them their server-held sessions (README.md).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: slv-server
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: slv-server}
  minReplicas: 2
  maxReplicas: 8
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
  behavior:
    # Slow to shrink: a removed pod drops its sessions and its clients' keep-alive connections.
    scaleDown:
      stabilizationWindowSeconds: 300
