"""Monte Carlo safety campaigns: many encounters, each flown with and without avoidance.

A :class:`CampaignSpec` describes what to sample (pairwise encounters with a miss
distance and crossing angle, or many UAVs in an area), which law to fly and which
surveillance faults to apply. :func:`run_campaign` flies it in batches, in local
processes or on a Dask cluster, into resumable Parquet part files, and writes the
statistics (violation rate, paired risk ratio, separation quantiles, safety volumes).
Every run is reproducible from ``(seed, run_id)`` alone.

Heavy dependencies (pyarrow, dask) are imported only when results are written or a
cluster is used.
"""

from __future__ import annotations

from wingfield.campaign.engine import CampaignOutcome, default_workers, run_campaign
from wingfield.campaign.flight import BatchFlight, fly_batch, fly_world, unmitigated
from wingfield.campaign.runs import RESULT_COLUMNS, run_batch
from wingfield.campaign.sampling import BatchSetup, pairwise_geometry, sample_batch
from wingfield.campaign.spec import (
    DEFAULT_VOLUMES,
    CampaignSpec,
    FaultSpec,
    MultiEncounter,
    PairwiseEncounter,
)
from wingfield.campaign.summary import paired_risk_ratio, summarize, wilson_interval

__all__ = [
    "DEFAULT_VOLUMES",
    "RESULT_COLUMNS",
    "BatchFlight",
    "BatchSetup",
    "CampaignOutcome",
    "CampaignSpec",
    "FaultSpec",
    "MultiEncounter",
    "PairwiseEncounter",
    "default_workers",
    "fly_batch",
    "fly_world",
    "paired_risk_ratio",
    "pairwise_geometry",
    "run_batch",
    "run_campaign",
    "sample_batch",
    "summarize",
    "unmitigated",
    "wilson_interval",
]
