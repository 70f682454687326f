# Shared helpers of the rules: the scripts read the whole config through snakemake.config.


def month_logs(stage):
    """Log file pattern of a per-month rule of `stage`."""
    return f"logs/{stage}/{{month}}.log"


# The `hab` command of the Python that runs Snakemake (shell rules need no activated venv).
HAB_CMD = f"{sys.executable} -m hab.cli"
