# A local Ray instance on 127.0.0.1 with all CPUs (ClusterConfig's defaults, distributed/settings.py);
# cluster.address=auto or HOST:PORT or ray://... joins a running cluster instead.
