"""Mission definition: validated scenarios (thesis ch. 2) and the geometry they imply."""

from flightsw.mission.scenario import Scenario, load_scenario, reference_scenario_path

__all__ = ["Scenario", "load_scenario", "reference_scenario_path"]
