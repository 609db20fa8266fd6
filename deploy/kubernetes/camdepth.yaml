# camdepthd on Kubernetes: identical, stateless pods behind a Service, scaled on CPU.
# kubectl apply -f deploy/kubernetes/camdepth.yaml. The image is the Debian package installed on
# debian:12 (deploy/kubernetes/Containerfile). tests/server/test_scale_out.py checks that the
# probes, ports and limits here agree with the daemon's.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: camdepth
  labels:
    app.kubernetes.io/name: camdepth
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: camdepth
  template:
    metadata:
      labels:
        app.kubernetes.io/name: camdepth
    spec:
      # SIGTERM makes camdepthd stop accepting, finish what is queued (each request within its
      # 30 s deadline) and exit 0: the grace period covers that.
      terminationGracePeriodSeconds: 45
      containers:
        - name: camdepthd
          image: camdepth:0.1.0
          args: ["--config", "/etc/camdepth/camdepthd.conf", "--listen", "0.0.0.0:8080",
                 "--cache-dir", "/var/cache/camdepth"]
          ports:
            - name: http
              containerPort: 8080
          # Ready once the model is loaded and its warm-up inference ran; the first start on a
          # CPU builds the kernels (a minute or two with PoCL), hence the startup probe's room.
          startupProbe:
            httpGet: {path: /v1/health/ready, port: http}
            periodSeconds: 5
            failureThreshold: 60
          readinessProbe:
            httpGet: {path: /v1/health/ready, port: http}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet: {path: /v1/health/live, port: http}
            periodSeconds: 10
            failureThreshold: 3
          lifecycle:
            # The endpoints controller removes a terminating pod a moment after SIGTERM; waiting
            # first keeps requests routed in that moment from being refused.
            preStop:
              exec:
                command: ["sleep", "5"]
          resources:
            # One worker per device (the CPU through PoCL here) using every core it is given; a
            # request holds its image and maps (tens of MB), max_in_flight (4) of them at once.
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "4", memory: 2Gi}
          volumeMounts:
            - {name: kernel-cache, mountPath: /var/cache/camdepth}
      volumes:
        - name: kernel-cache
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: camdepth
spec:
  selector:
    app.kubernetes.io/name: camdepth
  ports:
    - name: http
      port: 8080
      targetPort: http
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: camdepth
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: camdepth
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
