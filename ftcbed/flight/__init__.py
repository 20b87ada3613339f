"""One flight: the builder, the loop, the record, the metrics, the comparison."""
