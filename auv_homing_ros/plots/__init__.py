"""Figures: of a run (the paper's Figs. 2-4, V3), of a campaign, of a tuning, of a log and of a re-run.

Every figure follows the code pattern of :mod:`.base`.
"""

from auv_homing_ros.plots.campaign_figures import plot_campaign
from auv_homing_ros.plots.log_figures import plot_log
from auv_homing_ros.plots.rerun_figure import plot_rerun
from auv_homing_ros.plots.run_figures import plot_run
from auv_homing_ros.plots.tuning_figure import plot_tuning

__all__ = ["plot_campaign", "plot_log", "plot_rerun", "plot_run", "plot_tuning"]
