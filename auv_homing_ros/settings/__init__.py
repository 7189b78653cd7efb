"""Settings: the registry of every setting, scenario files, parameter files and the data-file loaders."""

from auv_homing_ros.settings.files import (
    config_dir,
    load_array,
    load_array_file,
    load_vehicle,
    preset_file,
    share_dir,
    vehicle_from_mapping,
)
from auv_homing_ros.settings.param_files import (
    node_values,
    overlay_file,
    parameter_file,
    read_parameter_file,
    write_parameter_files,
    yaml_value,
)
from auv_homing_ros.settings.registry import (
    NODES,
    SETTINGS,
    group_settings,
    node_setting,
    node_settings,
    scenario_section,
    setting,
)
from auv_homing_ros.settings.scenario import Scenario, apply_overrides, load_scenario, parse_scenario
from auv_homing_ros.settings.setting import REQUIRED, Setting, SettingValueError, normalized, problem
from auv_homing_ros.settings.values import SettingValues, control_gains, validated

__all__ = [
    "NODES",
    "REQUIRED",
    "SETTINGS",
    "Scenario",
    "Setting",
    "SettingValueError",
    "SettingValues",
    "apply_overrides",
    "config_dir",
    "control_gains",
    "group_settings",
    "load_array",
    "load_array_file",
    "load_scenario",
    "load_vehicle",
    "node_setting",
    "node_settings",
    "node_values",
    "normalized",
    "overlay_file",
    "parameter_file",
    "parse_scenario",
    "preset_file",
    "problem",
    "read_parameter_file",
    "scenario_section",
    "setting",
    "share_dir",
    "validated",
    "vehicle_from_mapping",
    "write_parameter_files",
    "yaml_value",
]
