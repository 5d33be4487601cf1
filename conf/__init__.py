"""The Hydra configs, importable as parkzero.conf: setup.py maps this package to conf/ at the
repository root, so an installed wheel and an editable install find them by the same import
(parkzero.cli.config.conf_dir)."""
