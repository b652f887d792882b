# slv-server replicas (DESIGN §8; probes and shutdown as in ../shared/reference/serving.md §4).
# The image is docker/Dockerfile's server target, pushed where the cluster can pull it.
# SLV_STATE_KEY comes from the Secret `slv-server` (README.md says how to make it).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: slv-server
  labels: {app.kubernetes.io/name: slv-server}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: slv-server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: slv-server}
    spec:
      # SIGTERM starts the server's own drain (readiness 503 at once, listener closed after
      # SLV_DRAIN_SECONDS, in-flight requests answered), so no preStop sleep is needed. Worst
      # case: 5 s drain + 10 s idle keep-alive + 5 + 5 s read/write timeouts + 19 s of queued
      # model calls (16 of 1.2 s: 100 ER iterations on a 500-byte instruction) < 50 s.
      terminationGracePeriodSeconds: 50
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: server
          image: slv-server:latest
          ports:
            - {name: http, containerPort: 8080}
          env:
            # SLV_HOST=0.0.0.0 and SLV_MODEL come from the image.
            - {name: SLV_THREADS, value: "2"}
            # Endpoint removal reaches kube-proxy and ingresses asynchronously: keep serving
            # existing work for a few seconds after readiness falls.
            - {name: SLV_DRAIN_SECONDS, value: "5"}
            - name: SLV_STATE_KEY
              valueFrom:
                secretKeyRef: {name: slv-server, key: state-key}
          # 2 CPUs for the 2 compute threads (requests = limits: no CFS throttling of the OpenMP
          # team). Memory: the default model is a few MB; the heap is never trimmed
          # (retain_freed_memory), so the limit covers the peak. Not measured: watch RSS.
          resources:
            requests: {cpu: "2", memory: 256Mi}
            limits: {cpu: "2", memory: 512Mi}
          # The model loads in the background after the listener opens; until then ready is 503.
          startupProbe:
            httpGet: {path: /v2/health/ready, port: http}
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 60
          # Live never depends on the model or on busy workers (a failure restarts the pod).
          livenessProbe:
            httpGet: {path: /v2/health/live, port: http}
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          readinessProbe:
            httpGet: {path: /v2/health/ready, port: http}
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
