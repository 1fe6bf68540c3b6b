within StabilizedPlatform;
package Interfaces "Connectors and partial base models"
end Interfaces;
