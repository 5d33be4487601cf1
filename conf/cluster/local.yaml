address: null   # null: start a local Ray instance on 127.0.0.1; "auto" or "HOST:PORT" or ray://... to join one
num_cpus: null  # local instance only; null = all CPUs of this machine
temp_dir: null  # local instance only; Ray's session/log directory (default /tmp/ray)
