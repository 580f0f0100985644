# A batch script rendered as a Kubernetes Indexed Job: pod i renders items i, i+8, i+16, ... of the batch.
#   kubectl create configmap mdmp-script --from-file=batch.json
#   kubectl apply -f docs/cluster/render-batch-job.yaml
# The outputs go to the PersistentVolumeClaim "mdmp-out" (create it first, ReadWriteMany).
apiVersion: batch/v1
kind: Job
metadata:
  name: mdmp-render
spec:
  completionMode: Indexed
  completions: 8          # the number of shards
  parallelism: 8
  backoffLimitPerIndex: 2 # a failed shard is retried on its own (Kubernetes >= 1.28; else use backoffLimit)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: mdmp-studio:latest   # docker build -t mdmp-studio . (push it to the cluster's registry)
          args: ["render", "/script/batch.json", "--shard", "$(JOB_COMPLETION_INDEX)/8", "--out-dir", "/out", "--resume"]
          env:
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {cpu: "2", memory: 8Gi}
          volumeMounts:
            - {name: script, mountPath: /script}
            - {name: out, mountPath: /out}
            - {name: cache, mountPath: /cache}
      volumes:
        - name: script
          configMap: {name: mdmp-script}
        - name: out
          persistentVolumeClaim: {claimName: mdmp-out}
        - name: cache
          emptyDir: {}
