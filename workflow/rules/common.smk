# Shared helpers of the rules: the scripts read the whole config through snakemake.config.


def month_logs(stage):
    """Log file pattern of a per-month rule of `stage`."""
    return f"logs/{stage}/{{month}}.log"
