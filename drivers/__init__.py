"""Radio drivers: the CRTP codec, a mocked Crazyradio and a cflib-backed real radio.

drivers.crtp        the packets, byte for byte what cflib sends (encode / decode)
drivers.uri         radio:// and udp:// URIs
drivers.link        the one driver interface (RadioDriver, Link, LinkStats)
drivers.mock_radio  the mocked Crazyradio on the sim clock (and its air between processes)
drivers.cflib_radio the real radio through cflib's link drivers (optional extra `.[radio]`)
drivers.mocap_frame the motion-capture frame payload that any mocap source publishes
docs/radio_and_sim.md describes all of it.
"""
