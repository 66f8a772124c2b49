"""Bridge monitoring (issue 26): the estimate store, each bridge's trend and change test, the
HTML report."""

from __future__ import annotations

from .store import SCHEMA_VERSION, EstimateStore, StoredEstimate, record_from_estimate, records_from_bags

__all__ = ["SCHEMA_VERSION", "EstimateStore", "StoredEstimate", "record_from_estimate", "records_from_bags"]
