"""DreamerV2 network building blocks: MLPs, the RSSM, the multi-modal encoder/decoder and heads."""
