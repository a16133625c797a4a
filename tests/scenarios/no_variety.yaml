# Body-centred framing alone: no moving cameras while babbling.
viewpoint_variety: {azimuth_deg: 0.0, elevation_deg: 0.0}
