# A sweep as a Kubernetes Indexed Job (issue 17): the same shards the Slurm
# executor runs, one per completion index, from the amb-sim image.
#
# Every pod runs `amb sweep /sweep/sweep.json --shard INDEX:4:/results/rows_INDEX.jsonl`:
# shard INDEX of 4 (split as the Slurm executor splits them, app/codec/sweep.hpp
# shard_range), its rows appended to its own JSONL file on a shared volume. A
# pod that is killed and restarted (backoffLimitPerIndex) continues its shard:
# rows already in its file are skipped, a torn last line is set aside. Rows are
# bitwise those of `amb sweep` with the local executor and the same seed.
# Afterwards, import the files (each sample once) and summarise: the same sweep
# file with "import_rows": ["/results/rows_0.jsonl", ...] through amb sweep or
# POST /api/v1/runs (kind sweep: rows into SQLite). docs/SWEEPS.md.
#
#   kubectl create configmap amb-sweep --from-file=sweep.json=examples/sweep/paper_lqg2_robustness.json
#   kubectl apply -f docker/sweep-indexed-job.yaml
#
# Not exercised here: there is no Kubernetes cluster on these machines (no
# container engine runs at all; see DESIGN.md section 6). The shard command
# line itself is tested by cli.sweep_commands and slurm.sweep.
apiVersion: batch/v1
kind: Job
metadata:
  name: amb-sweep
spec:
  completionMode: Indexed
  completions: 4          # = the N of --shard INDEX:N:...
  parallelism: 4
  backoffLimitPerIndex: 2 # retries of one shard (Kubernetes >= 1.28; older: backoffLimit)
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: localhost/amb-sim:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec /usr/local/bin/amb sweep /sweep/sweep.json --threads 1
              --shard "${JOB_COMPLETION_INDEX}:4:/results/rows_${JOB_COMPLETION_INDEX}.jsonl"
              --out "/results/result_${JOB_COMPLETION_INDEX}.json"
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: sweep, mountPath: /sweep, readOnly: true}
            - {name: results, mountPath: /results}
      volumes:
        - name: sweep
          configMap: {name: amb-sweep}
        - name: results
          persistentVolumeClaim: {claimName: amb-sweep-results}  # ReadWriteMany: every pod writes its own file
