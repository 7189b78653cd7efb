"""Monte Carlo campaigns (distributions, seeding, local or Dask execution) and gain tuning on them."""

from auv_homing_ros.campaign.distributions import (
    VARY_GRAMMAR,
    Distribution,
    Variation,
    parse_distribution,
    parse_vary,
)
from auv_homing_ros.campaign.execution import (
    ChunkResult,
    Progress,
    default_batch_size,
    peak_rss_bytes,
    run_campaign,
    run_chunk,
)
from auv_homing_ros.campaign.results import CampaignResult
from auv_homing_ros.campaign.spec import CampaignSpec, make_campaign
from auv_homing_ros.campaign.tuning import Gains, Problem, Task, TuneProgress, TuneResult, evaluate_all, tune

__all__ = [
    "VARY_GRAMMAR",
    "CampaignResult",
    "CampaignSpec",
    "ChunkResult",
    "Distribution",
    "Gains",
    "Problem",
    "Progress",
    "Task",
    "TuneProgress",
    "TuneResult",
    "Variation",
    "default_batch_size",
    "evaluate_all",
    "make_campaign",
    "parse_distribution",
    "parse_vary",
    "peak_rss_bytes",
    "run_campaign",
    "run_chunk",
    "tune",
]
