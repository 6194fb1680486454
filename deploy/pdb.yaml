# A voluntary disruption (a node drain) takes one replica at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: swivel
  labels:
    app.kubernetes.io/name: swivel
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: swivel
