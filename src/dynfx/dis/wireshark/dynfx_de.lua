-- dynfx_de.lua: Wireshark/tshark dissector for dynfx's Destructible Entity PDUs (DIS types 230-235,
-- the thesis's draft DIS 3.0 PDUs: Create/Modify, Deletion, Request ID, Reply ID, Request Object,
-- Reply Object). Every other PDU type goes to Wireshark's own DIS dissector, one PDU of a bundle
-- at a time (so bundles are dissected whole, which the built-in dissector does not do).
--
--   tshark -X lua_script:dynfx_de.lua -r capture.pcap -V
--   wireshark -X lua_script:dynfx_de.lua capture.pcap     (or copy it to your personal plugins folder)
--
-- Port: UDP 3000 (DIS's usual port); change it under Preferences > Protocols > DYNFX_DE, or use
-- tshark's `-o dynfx_de.port:N`. Field names: dynfx_de.* (see docs/dis.md).

local p = Proto("dynfx_de", "dynfx DIS Destructible Entity PDUs")
p.prefs.port = Pref.uint("UDP port", 3000, "UDP port of the DIS exercise")

local pdu_types = {
  [230] = "Create/Modify", [231] = "Deletion", [232] = "Request ID",
  [233] = "Reply ID", [234] = "Request Object", [235] = "Reply Object",
}
local standard_types = {
  [1] = "Entity State", [2] = "Fire", [3] = "Detonation", [20] = "Data", [25] = "Transmitter",
  [26] = "Signal", [41] = "Environmental Process", [43] = "Point Object State", [72] = "Attribute",
}
local object_types = {
  [0] = "Other", [1] = "Crater", [2] = "Berm", [3] = "Ditch", [4] = "Building", [5] = "Bridge",
  [6] = "Tree", [7] = "Rubble", [8] = "Road", [9] = "Wall", [10] = "Vehicle hulk",
}
local materials = {
  [0] = "Other", [1] = "Soil", [2] = "Sand", [3] = "Rock", [4] = "Concrete", [5] = "Wood",
  [6] = "Steel", [7] = "Asphalt", [8] = "Water", [9] = "Mud", [10] = "Grass", [11] = "Brick",
}
local appearances = {
  [0] = "Deleted", [1] = "Intact", [2] = "Damaged", [3] = "Smoking", [4] = "Flaming",
  [5] = "Burnt", [6] = "Destroyed",
}

local f = {
  version = ProtoField.uint8("dynfx_de.protocol_version", "Protocol version", base.DEC),
  exercise = ProtoField.uint8("dynfx_de.exercise_id", "Exercise ID", base.DEC),
  pdu_type = ProtoField.uint8("dynfx_de.pdu_type", "PDU type", base.DEC, pdu_types),
  family = ProtoField.uint8("dynfx_de.protocol_family", "Protocol family", base.DEC),
  timestamp = ProtoField.uint32("dynfx_de.timestamp", "Timestamp", base.HEX),
  seconds = ProtoField.double("dynfx_de.timestamp_seconds", "Time past the hour (s)"),
  absolute = ProtoField.bool("dynfx_de.timestamp_absolute", "Absolute time"),
  length = ProtoField.uint16("dynfx_de.length", "Length", base.DEC),
  status = ProtoField.uint8("dynfx_de.pdu_status", "PDU status (DIS 7)", base.HEX),
  site = ProtoField.uint16("dynfx_de.sequence.site", "Site", base.DEC),
  host = ProtoField.uint16("dynfx_de.sequence.host", "Host", base.DEC),
  number = ProtoField.uint16("dynfx_de.sequence.number", "Sequence number", base.DEC),
  object_id = ProtoField.uint16("dynfx_de.object_id", "Object ID", base.DEC),
  object_type = ProtoField.uint16("dynfx_de.object_type", "Object type", base.DEC, object_types),
  material = ProtoField.uint16("dynfx_de.object_material", "Object material", base.DEC, materials),
  loc_x = ProtoField.double("dynfx_de.location.x", "X"),
  loc_y = ProtoField.double("dynfx_de.location.y", "Y"),
  loc_z = ProtoField.double("dynfx_de.location.z", "Z"),
  psi = ProtoField.float("dynfx_de.orientation.psi", "Psi"),
  theta = ProtoField.float("dynfx_de.orientation.theta", "Theta"),
  phi = ProtoField.float("dynfx_de.orientation.phi", "Phi"),
  zmin = ProtoField.float("dynfx_de.height.min", "Z minimum"),
  zmax = ProtoField.float("dynfx_de.height.max", "Z maximum"),
  xmin = ProtoField.float("dynfx_de.length.min", "X minimum"),
  xmax = ProtoField.float("dynfx_de.length.max", "X maximum"),
  ymin = ProtoField.float("dynfx_de.width.min", "Y minimum"),
  ymax = ProtoField.float("dynfx_de.width.max", "Y maximum"),
  appearance = ProtoField.uint32("dynfx_de.appearance", "Appearance", base.DEC, appearances),
  count = ProtoField.uint16("dynfx_de.count", "Count", base.DEC),
  min_time = ProtoField.uint32("dynfx_de.min_time", "Minimum time", base.DEC),
  max_time = ProtoField.uint32("dynfx_de.max_time", "Maximum time", base.DEC),
  min_x = ProtoField.double("dynfx_de.min_bounds.x", "X"),
  min_y = ProtoField.double("dynfx_de.min_bounds.y", "Y"),
  min_z = ProtoField.double("dynfx_de.min_bounds.z", "Z"),
  max_x = ProtoField.double("dynfx_de.max_bounds.x", "X"),
  max_y = ProtoField.double("dynfx_de.max_bounds.y", "Y"),
  max_z = ProtoField.double("dynfx_de.max_bounds.z", "Z"),
  padding = ProtoField.bytes("dynfx_de.padding", "Padding"),
}
p.fields = {
  f.version, f.exercise, f.pdu_type, f.family, f.timestamp, f.seconds, f.absolute, f.length, f.status,
  f.site, f.host, f.number, f.object_id, f.object_type, f.material, f.loc_x, f.loc_y, f.loc_z,
  f.psi, f.theta, f.phi, f.zmin, f.zmax, f.xmin, f.xmax, f.ymin, f.ymax, f.appearance, f.count,
  f.min_time, f.max_time, f.min_x, f.min_y, f.min_z, f.max_x, f.max_y, f.max_z, f.padding,
}

local e_length = ProtoExpert.new("dynfx_de.bad_length", "Length field disagrees with the layout",
                                 expert.group.MALFORMED, expert.severity.ERROR)
local e_count = ProtoExpert.new("dynfx_de.bad_count", "Count field disagrees with the list",
                                expert.group.MALFORMED, expert.severity.ERROR)
p.experts = { e_length, e_count }

-- Wireshark 4.0 does not register its DIS dissector by name: take its handle from the UDP port
-- table (it sits on port 3000) before ours replaces it there
local dis_dissector = DissectorTable.get("udp.port"):get_dissector(3000)

local function header(tvb, tree, off)
  local h = tree:add(p, tvb(off, 12), "Header")
  h:add(f.version, tvb(off, 1))
  h:add(f.exercise, tvb(off + 1, 1))
  h:add(f.pdu_type, tvb(off + 2, 1))
  h:add(f.family, tvb(off + 3, 1))
  local ts = tvb(off + 4, 4):uint()
  h:add(f.timestamp, tvb(off + 4, 4))
  h:add(f.seconds, tvb(off + 4, 4), math.floor(ts / 2) * 3600.0 / 2147483648.0)
  h:add(f.absolute, tvb(off + 4, 4), ts % 2 == 1)
  h:add(f.length, tvb(off + 8, 2))
  if tvb(off, 1):uint() >= 7 then
    h:add(f.status, tvb(off + 10, 1))
  end
end

local function sequence(tvb, tree, off, label)
  local s = tree:add(p, tvb(off, 8), label)
  s:add(f.site, tvb(off, 2))
  s:add(f.host, tvb(off + 2, 2))
  s:add(f.number, tvb(off + 4, 2))
  s:append_text(string.format(": %d.%d #%d", tvb(off, 2):uint(), tvb(off + 2, 2):uint(), tvb(off + 4, 2):uint()))
end

local function location(tvb, tree, off, label, fx, fy, fz)
  local t = tree:add(p, tvb(off, 24), label)
  t:add(fx, tvb(off, 8))
  t:add(fy, tvb(off + 8, 8))
  t:add(fz, tvb(off + 16, 8))
end

-- the 80 bytes of Create/Modify fields from the sequence record to the appearance
local function record(tvb, tree, off, label)
  local r = tree:add(p, tvb(off, 80), label)
  sequence(tvb, r, off, "Sequence")
  r:add(f.object_id, tvb(off + 8, 2))
  r:add(f.object_type, tvb(off + 10, 2))
  r:add(f.material, tvb(off + 12, 2))
  location(tvb, r, off + 16, "Location", f.loc_x, f.loc_y, f.loc_z)
  local o = r:add(p, tvb(off + 40, 12), "Orientation")
  o:add(f.psi, tvb(off + 40, 4))
  o:add(f.theta, tvb(off + 44, 4))
  o:add(f.phi, tvb(off + 48, 4))
  r:add(f.zmin, tvb(off + 52, 4))
  r:add(f.zmax, tvb(off + 56, 4))
  r:add(f.xmin, tvb(off + 60, 4))
  r:add(f.xmax, tvb(off + 64, 4))
  r:add(f.ymin, tvb(off + 68, 4))
  r:add(f.ymax, tvb(off + 72, 4))
  r:add(f.appearance, tvb(off + 76, 4))
  r:append_text(string.format(": object %d", tvb(off + 8, 2):uint()))
end

local fixed = { [230] = 92, [231] = 48, [234] = 84 }

local function destructible(tvb, pinfo, tree, off, ptype, len)
  local t = tree:add(p, tvb(off, len), "dynfx " .. pdu_types[ptype] .. " PDU")
  header(tvb, t, off)
  if fixed[ptype] and len ~= fixed[ptype] then
    t:add_proto_expert_info(e_length, string.format("length %d, the layout needs %d", len, fixed[ptype]))
    return
  end
  if ptype == 230 then
    record(tvb, t, off + 12, "Create/Modify")
  elseif ptype == 231 then
    sequence(tvb, t, off + 12, "Sequence")
    t:add(f.object_id, tvb(off + 20, 2))
    location(tvb, t, off + 24, "Location", f.loc_x, f.loc_y, f.loc_z)
  elseif ptype == 232 or ptype == 233 then
    if len < 16 or (len - 16) % 8 ~= 0 then
      t:add_proto_expert_info(e_length, string.format("length %d is not 16 + 8n", len))
      return
    end
    local n = (len - 16) / 8
    local ci = t:add(f.count, tvb(off + 12, 2))
    if tvb(off + 12, 2):uint() ~= n then
      ci:add_proto_expert_info(e_count, string.format("count %d, the length holds %d", tvb(off + 12, 2):uint(), n))
    end
    for i = 0, n - 1 do
      sequence(tvb, t, off + 16 + 8 * i, string.format("Maximum sequence number %d", i + 1))
    end
  elseif ptype == 234 then
    sequence(tvb, t, off + 12, "Minimum sequence")
    sequence(tvb, t, off + 20, "Maximum sequence")
    t:add(f.min_time, tvb(off + 28, 4))
    t:add(f.max_time, tvb(off + 32, 4))
    location(tvb, t, off + 36, "Minimum bounds", f.min_x, f.min_y, f.min_z)
    location(tvb, t, off + 60, "Maximum bounds", f.max_x, f.max_y, f.max_z)
  elseif ptype == 235 then
    if len < 16 or (len - 16) % 80 ~= 0 then
      t:add_proto_expert_info(e_length, string.format("length %d is not 16 + 80n", len))
      return
    end
    local n = (len - 16) / 80
    local ci = t:add(f.count, tvb(off + 14, 2))  -- padding first, then count (thesis Table 11)
    if tvb(off + 14, 2):uint() ~= n then
      ci:add_proto_expert_info(e_count, string.format("count %d, the length holds %d", tvb(off + 14, 2):uint(), n))
    end
    for i = 0, n - 1 do
      record(tvb, t, off + 16 + 80 * i, string.format("Record %d", i + 1))
    end
  end
end

function p.dissector(tvb, pinfo, tree)
  local total = tvb:len()
  local off = 0
  local names = {}
  while total - off >= 12 do
    local version = tvb(off, 1):uint()
    local ptype = tvb(off + 2, 1):uint()
    local len = tvb(off + 8, 2):uint()
    if version < 4 or version > 7 or len < 12 or off + len > total then
      break
    end
    if pdu_types[ptype] then
      destructible(tvb, pinfo, tree, off, ptype, len)
      names[#names + 1] = pdu_types[ptype]
    elseif dis_dissector then
      dis_dissector:call(tvb(off, len):tvb(), pinfo, tree)
      names[#names + 1] = standard_types[ptype] or ("DIS type " .. ptype)
    end
    off = off + len
  end
  if off < total then
    tree:add(p, tvb(off), "Undecodable bytes"):add_proto_expert_info(e_length, "bytes after the last whole PDU")
  end
  pinfo.cols.protocol = "DIS/dynfx"
  pinfo.cols.info = table.concat(names, ", ")
  return total
end

local udp = DissectorTable.get("udp.port")
local registered = nil
local function register_port()
  if registered ~= p.prefs.port then
    if registered then udp:remove(registered, p) end
    udp:add(p.prefs.port, p)
    registered = p.prefs.port
  end
end
p.prefs_changed = register_port
register_port()
