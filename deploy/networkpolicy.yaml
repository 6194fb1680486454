# The public port from anywhere the cluster routes; the metrics port (metrics and probes; the
# kubelet's probes are not subject to NetworkPolicy) only from the monitoring namespace.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: swivel
  labels:
    app.kubernetes.io/name: swivel
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: swivel
  policyTypes: ["Ingress"]
  ingress:
    - ports:
        - { port: http, protocol: TCP }
    - from:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: monitoring
      ports:
        - { port: metrics, protocol: TCP }
