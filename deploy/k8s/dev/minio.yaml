# A single-node MinIO for the dev overlay: the object store every service keeps its state and artifacts in.
# The image is built from source at setup.sh's pinned version (deploy/containers/minio.Containerfile).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/component: object-store
    app.kubernetes.io/part-of: bridgeinspect
spec:
  accessModes:
  - ReadWriteOnce
  resources:
    requests:
      storage: 20Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/component: object-store
    app.kubernetes.io/part-of: bridgeinspect
spec:
  replicas: 1
  strategy:
    type: Recreate  # one writer of the volume at a time
  selector:
    matchLabels:
      app.kubernetes.io/name: minio
  template:
    metadata:
      labels:
        app.kubernetes.io/name: minio
        app.kubernetes.io/component: object-store
        app.kubernetes.io/part-of: bridgeinspect
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false  # a MINIO_PORT variable would be read by MinIO itself
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
      - name: minio
        image: bridgeinspect/minio:v0.0.0-20260212201848-7aac2a2c5b7c
        imagePullPolicy: IfNotPresent
        command:
        - /usr/local/bin/minio
        args:
        - server
        - /data
        - --address
        - :9000
        - --quiet
        env:
        - name: MINIO_ROOT_USER
          valueFrom:
            secretKeyRef:
              name: bridgeinspect-s3
              key: access-key
        - name: MINIO_ROOT_PASSWORD
          valueFrom:
            secretKeyRef:
              name: bridgeinspect-s3
              key: secret-key
        - name: MINIO_BROWSER
          value: "off"
        - name: MINIO_UPDATE
          value: "off"
        ports:
        - name: s3
          containerPort: 9000
        readinessProbe:
          httpGet:
            path: /minio/health/ready
            port: s3
          periodSeconds: 5
          failureThreshold: 2
        livenessProbe:
          httpGet:
            path: /minio/health/live
            port: s3
          periodSeconds: 20
          failureThreshold: 3
        resources:
          requests:
            cpu: 250m
            memory: 512Mi
          limits:
            memory: 2Gi
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        volumeMounts:
        - name: data
          mountPath: /data
        - name: tmp
          mountPath: /tmp
      volumes:
      - name: data
        persistentVolumeClaim:
          claimName: minio
      - name: tmp
        emptyDir:
          sizeLimit: 1Gi
---
apiVersion: v1
kind: Service
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/component: object-store
    app.kubernetes.io/part-of: bridgeinspect
spec:
  selector:
    app.kubernetes.io/name: minio
  ports:
  - name: s3
    port: 9000
    targetPort: s3
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: minio
  labels:
    app.kubernetes.io/name: minio
    app.kubernetes.io/part-of: bridgeinspect
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: minio
  policyTypes:
  - Ingress
  ingress:
  - from:
    - podSelector:
        matchLabels:
          app.kubernetes.io/part-of: bridgeinspect
    ports:
    - port: s3
