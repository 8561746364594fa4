# pivot datagen as a Kubernetes Indexed Job: completion index i writes shard i of a seed range into
# a volume every pod mounts (docs/datagen.md). Set completions to ceil(DATAGEN_SCENES /
# DATAGEN_SHARD_SCENES), the image to one with pivot installed, and the claim to a ReadWriteMany
# volume (NFS, CephFS, a cloud file store). A failed pod is retried per index (backoffLimitPerIndex,
# Kubernetes 1.29 and later; on older clusters use backoffLimit for the whole job); each retry skips
# its shard if a finished copy validates and redoes a partial one.
#
#   kubectl apply -f tools/k8s/datagen-job.yaml
#   kubectl wait --for=condition=complete job/pivot-datagen --timeout=12h
#   pivot log merge /data/pivot-data.mcap /data/pivot-data   # from any pod or host with the volume
apiVersion: batch/v1
kind: Job
metadata:
  name: pivot-datagen
  labels:
    app: pivot-datagen
spec:
  completionMode: Indexed
  completions: 100        # shards: ceil(DATAGEN_SCENES / DATAGEN_SHARD_SCENES)
  parallelism: 32         # pods at once, one core each
  backoffLimitPerIndex: 3
  maxFailedIndexes: 10
  template:
    metadata:
      labels:
        app: pivot-datagen
    spec:
      restartPolicy: Never
      containers:
        - name: datagen
          image: registry.example.com/pivot:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec pivot datagen --quiet --out /data/pivot-data
              --first-seed "$DATAGEN_FIRST_SEED" --scenes "$DATAGEN_SCENES"
              --shard-scenes "$DATAGEN_SHARD_SCENES" --shard "$JOB_COMPLETION_INDEX"
              $DATAGEN_ARGS
          env:
            - name: DATAGEN_FIRST_SEED
              value: "1"
            - name: DATAGEN_SCENES
              value: "10000"
            - name: DATAGEN_SHARD_SCENES
              value: "100"
            - name: DATAGEN_ARGS
              value: "--params-per-scene 20"
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
            limits:
              cpu: "1"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: pivot-datagen
