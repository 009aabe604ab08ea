# The paper's sigma x lambda grid (Table 3) as an Indexed Job: 16 cells x
# 3 seeds = 48 completions, 4 at a time; pod i runs
# `crowdrl grid --cell=i` on a shared ReadWriteMany volume, so the cells'
# run directories and the aggregate (grid.md, grid.csv, heatmaps) collect in
# one place. A failed pod is retried by the Job and resumes its cell.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: crowdrl-grid
labels:
  - pairs:
      app.kubernetes.io/name: crowdrl
      app.kubernetes.io/component: grid
resources:
  - grid-job.yaml
  - grid-pvc.yaml
images:
  - name: crowdrl
    newName: crowdrl
    newTag: latest
