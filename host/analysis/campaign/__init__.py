"""Campaigns: many recordings and simulations evaluated the same way, summarised and ranked
(``tcm campaign run``, docs/campaigns.md), on Dask when one machine is not enough."""
