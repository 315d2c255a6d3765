"""Tools around InvertedPendulum.fmu and StateFeedback.fmu."""
