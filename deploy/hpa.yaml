# Planning is CPU-bound: scale on CPU against the 1-CPU request.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: swivel
  labels:
    app.kubernetes.io/name: swivel
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: swivel
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
