"""A Dask cluster on SLURM with dask-jobqueue (pip install 'orthosis-cli[cluster]'); keep it running
while a command sends its work there with ``--dask ADDRESS``:

    python dask_cluster.py &
    orthosis viability --model model.h5 --controller mbc.yaml --config fine.yaml \
        --dask "$(cat scheduler_address)" --out map.h5
"""

from pathlib import Path

from dask_jobqueue import SLURMCluster

cluster = SLURMCluster(cores=16, processes=16, memory="32GB", walltime="02:00:00", queue="normal")
cluster.scale(jobs=8)  # 8 SLURM jobs x 16 single-threaded workers
Path("scheduler_address").write_text(cluster.scheduler_address)
input(f"scheduler at {cluster.scheduler_address}; press Enter to shut the cluster down\n")
