within StabilizedPlatform.Interfaces;
partial model PartialTwoFlanges "Component with two rotational flanges"
  Flange_a flange_a "Flange a (driving side)";
  Flange_b flange_b "Flange b (driven side)";
end PartialTwoFlanges;
