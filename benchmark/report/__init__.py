"""`bench report`: tables, statistics and figures from results folders. It never trains anything."""
